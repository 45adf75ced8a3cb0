# Protocol codecs (core/protocol), the DBC (docs/driftwatch.dbc, via /usr/bin/python3 + canmatrix) and the feed
# library (host-sim/feed). Test case names start with "protocol." or "feed.": ctest -R '^(protocol|feed)\.'
driftwatch_add_test(protocol_tests
  SOURCES test_crc8.cpp test_codecs.cpp test_tracking.cpp test_dbc.cpp
  LIBS driftwatch_protocol)
driftwatch_add_test(feed_tests SOURCES test_fault_spec.cpp test_feeder.cpp test_candump.cpp LIBS driftwatch_feed)
