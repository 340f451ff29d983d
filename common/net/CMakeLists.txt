# Asio wrapper, length-prefixed protobuf framing, sessions, auth, addresses (DESIGN §2, §6).
# Asio is header-only; Boost::system carries its error codes.
find_package(Boost 1.74 REQUIRED COMPONENTS system)

add_library(zc_net address.cpp auth.cpp blocking.cpp framing.cpp handshake.cpp messages.cpp
  session.cpp)
add_library(zc::net ALIAS zc_net)
target_link_libraries(zc_net
  PUBLIC zc::util zc::proto Boost::system Threads::Threads
  PRIVATE zc::warnings OpenSSL::Crypto)
