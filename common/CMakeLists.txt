# common/: host-side code the daemon (firmware/) and the host tools (host-sim/) both depend on. Host only
# (std::string, exceptions); never linked into core/.
add_subdirectory(cli)
