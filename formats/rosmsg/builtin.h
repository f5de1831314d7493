#pragma once
// Built-in definitions of the standard message types the importer decodes, in both dialects,
// as their packages define them (sensor_msgs, nav_msgs, geometry_msgs, std_msgs, tf2_msgs,
// tf, builtin_interfaces). They decode files that carry no definition (the old rosbag2 schema)
// and are the reference a file's own definition is checked against.
#include <string>
#include <string_view>

#include "formats/rosmsg/definition.h"

namespace strata::rosmsg {

// The definition text of one type (its own fields only, no MSG: sections), or nullptr.
const char* BuiltinText(std::string_view type, Dialect dialect);

// The schema of a standard type from the built-in texts; throws Error when `type` has none.
Schema BuiltinSchema(std::string_view type, Dialect dialect);

// Throws Error naming `where` when the file's schema of a standard type disagrees with the
// built-in one: the ROS 1 md5sum for ROS 1, the wire layout for ROS 2. Types without a
// built-in definition pass.
void CheckAgainstBuiltin(const Schema& file_schema, const std::string& where);

}  // namespace strata::rosmsg
