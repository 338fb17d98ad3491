// docs/openapi.json, embedded at build time (server/CMakeLists.txt, openapi_document.cpp.in).
#pragma once

#include <string_view>

namespace pdr::server {
extern const std::string_view kOpenApiJson;
}
