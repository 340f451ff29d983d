// What `zerocast workers|jobs|volumes` and `job ID` print for people: the master's JSON
// (master/listings.h) as aligned tables with human units. The JSON itself is what --json
// prints, unchanged; a key an older master does not send shows as "-".
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace zc::client {

std::string WorkersText(const nlohmann::json& listing);
// `ended_shown`: the listing has the ended jobs too (--all).
std::string JobsText(const nlohmann::json& listing, bool ended_shown);
std::string JobText(const nlohmann::json& job);
std::string VolumesText(const nlohmann::json& listing);
// "2026-12-21T20:41:07.250Z" as local time, "2026-12-21 21:41:07"; "-" for null.
std::string LocalTime(const nlohmann::json& iso_time);

}  // namespace zc::client
