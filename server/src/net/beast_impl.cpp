// The one translation unit of pdr::server that compiles Boost.Asio and Boost.Beast (see
// CMakeLists.txt): the other server sources see declarations only, which keeps builds short.
#include <boost/asio/impl/src.hpp>
#include <boost/beast/src.hpp>
