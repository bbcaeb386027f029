find_package(GTest REQUIRED)
# The tests build zstd frames by hand to feed the decoder bad ones.
find_package(zstd CONFIG REQUIRED)
# The crypto tests check the channel's nonce layout against libsodium's AEAD itself.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)

add_executable(net_tests
  address_test.cpp
  connection_test.cpp
  crypto_test.cpp
  encryption_test.cpp
  handshake_test.cpp
  listener_test.cpp
  message_test.cpp
  recording_test.cpp)
target_link_libraries(net_tests PRIVATE tessera_net GTest::gtest_main zstd::libzstd_shared
                                        PkgConfig::SODIUM
                                        Threads::Threads)
gtest_discover_tests(net_tests DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit TIMEOUT 120)
