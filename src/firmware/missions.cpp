// The built-in missions. Each is a static object: nothing is allocated to create one.
#include "calibmission/calibrate_mission.hpp"
#include "firmware/hold_mission.hpp"
#include "firmware/mission.hpp"

#include <cstring>

namespace vgfc::firmware {
namespace {
HoldMission g_hold;
calibmission::CalibrateMission g_calibrate;
struct Entry {
  const char* name;
  Mission* mission;
};
const Entry kMissions[] = {{"hold", &g_hold}, {"calibrate", &g_calibrate}};
}  // namespace

Mission* findMission(const char* name) {
  for (const Entry& e : kMissions)
    if (std::strcmp(e.name, name) == 0) return e.mission;
  return nullptr;
}

// The thesis missions (calibrate, draw) join this table with the mission module; until then
// the hold mission is the default.
const char* defaultMissionName() { return "hold"; }
const char* missionNames() { return "hold, calibrate"; }

}  // namespace vgfc::firmware
