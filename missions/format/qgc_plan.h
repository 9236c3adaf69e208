// Import of QGroundControl `.plan` files (JSON) into a Mission.
//
// Read: mission.items of type "SimpleItem" with command 16 (NAV_WAYPOINT: params[0] hold time s,
// params[3] yaw deg or null, params[4..6] latitude deg, longitude deg, altitude m), 22
// (NAV_TAKEOFF: params[6] altitude -> takeoff_height_m), 21 (NAV_LAND: end_action land, with a last
// waypoint above the landing point when it has coordinates), 20 (NAV_RETURN_TO_LAUNCH: a last
// waypoint above home, end_action land), 178 (DO_CHANGE_SPEED: params[1] m/s -> max_speed_mps, the
// largest one); mission.plannedHomePosition [lat, lon, alt AMSL] -> home; geoFence.polygons[] with
// inclusion true -> geofence.polygon (the first one). Altitude frames: 3/6 (relative to home) and
// 0/5 (AMSL). Other frames (terrain), other NAV commands and ComplexItems (surveys: flatten them in
// QGroundControl first) are errors; other DO_* commands are ignored with a warning.
//
// Local frame: a flat-earth (tangent plane) ENU approximation at the given origin:
//   north_m = (lat - lat0) * (M(lat0) + h0),   east_m = (lon - lon0) * (N(lat0) + h0) cos(lat0)
// (angles in rad; M, N the WGS-84 meridian and prime-vertical radii of curvature at lat0), world
// x = east, y = north, z = altitude AMSL - origin altitude. Relative altitudes are taken from the
// home altitude. The horizontal error grows with distance d roughly as d^2 / (2 R): ~8 cm at 1 km,
// fine for missions of a few hundred metres.
//
// Positions in the imported mission carry locations with the JSON path as the field
// ("mission.items[3]") and line:column of the item when they can be found in the text.
#pragma once

#include <string>

#include <Eigen/Core>

#include "missions/format/mission.h"

namespace kestrel::missions {

struct GeodeticOrigin {
  double latitude_deg = 0.0;
  double longitude_deg = 0.0;
  double altitude_m = 0.0;  // AMSL; world z = 0 here
};

// World (x east, y north, z up) coordinates of a geodetic point, flat-earth approximation.
Eigen::Vector3d world_from_geodetic(double latitude_deg, double longitude_deg, double altitude_m,
                                    const GeodeticOrigin& origin);

struct PlanImportOptions {
  GeodeticOrigin origin;
  std::string name;                 // default: the file name without extension
  MissionLimits limits;             // max_speed_mps replaced by DO_CHANGE_SPEED if present
  double takeoff_height_m = 1.5;    // replaced by NAV_TAKEOFF's altitude
  Geofence geofence;                // polygon replaced by the plan's inclusion polygon
  EndAction end_action = EndAction::kHold;  // replaced by NAV_LAND / RTL
};

// Parses the .plan JSON and validates the resulting mission (check_mission); never throws for bad
// input. The result has a mission when the JSON could be read as a plan.
MissionLoadResult import_qgc_plan_file(const std::string& path, const PlanImportOptions& options);
MissionLoadResult import_qgc_plan(const std::string& json_text, const std::string& file_name,
                                  const PlanImportOptions& options);

}  // namespace kestrel::missions
