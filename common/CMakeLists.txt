# Libraries that both sides use: the daemon (firmware/) and the host tools (host-sim/). Hosted only.
add_subdirectory(text)
add_subdirectory(modelio)
