// The one page of the web interface (page.html, embedded at build time: no build step that
// needs the network, no files to install beside the binary).
#pragma once

#include <string_view>

namespace zc::master::http {

std::string_view PageHtml();

}  // namespace zc::master::http
