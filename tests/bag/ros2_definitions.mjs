// ROS 2 (Humble) message definitions of the standard types, as `ros2msg` schema text (the root
// type's fields, then each dependency after a line of '=' and "MSG: pkg/Type").
const sep = "\n================================================================================\n";
const deps = {
  "builtin_interfaces/Time": "int32 sec\nuint32 nanosec",
  "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id",
  "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z",
  "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z",
  "geometry_msgs/Quaternion": "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1",
  "geometry_msgs/Pose": "Point position\nQuaternion orientation",
  "geometry_msgs/PoseWithCovariance": "Pose pose\nfloat64[36] covariance",
  "geometry_msgs/Twist": "Vector3  linear\nVector3  angular",
  "geometry_msgs/TwistWithCovariance": "Twist twist\nfloat64[36] covariance",
  "geometry_msgs/Transform": "Vector3 translation\nQuaternion rotation",
  "geometry_msgs/TransformStamped": "std_msgs/Header header\nstring child_frame_id\nTransform transform",
  "sensor_msgs/RegionOfInterest": "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify",
};
const roots = {
  "sensor_msgs/msg/LaserScan": ["std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\nfloat32 angle_increment\nfloat32 time_increment\nfloat32 scan_time\nfloat32 range_min\nfloat32 range_max\nfloat32[] ranges\nfloat32[] intensities",
    ["std_msgs/Header", "builtin_interfaces/Time"]],
  "nav_msgs/msg/Odometry": ["std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist",
    ["std_msgs/Header", "builtin_interfaces/Time", "geometry_msgs/PoseWithCovariance", "geometry_msgs/Pose", "geometry_msgs/Point", "geometry_msgs/Quaternion", "geometry_msgs/TwistWithCovariance", "geometry_msgs/Twist", "geometry_msgs/Vector3"]],
  "sensor_msgs/msg/Image": ["std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\nuint32 step\nuint8[] data",
    ["std_msgs/Header", "builtin_interfaces/Time"]],
  "sensor_msgs/msg/CompressedImage": ["std_msgs/Header header\nstring format\nuint8[] data",
    ["std_msgs/Header", "builtin_interfaces/Time"]],
  "sensor_msgs/msg/CameraInfo": ["std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] d\nfloat64[9]  k\nfloat64[9]  r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\nRegionOfInterest roi",
    ["std_msgs/Header", "builtin_interfaces/Time", "sensor_msgs/RegionOfInterest"]],
  "tf2_msgs/msg/TFMessage": ["geometry_msgs/TransformStamped[] transforms",
    ["geometry_msgs/TransformStamped", "std_msgs/Header", "builtin_interfaces/Time", "geometry_msgs/Transform", "geometry_msgs/Vector3", "geometry_msgs/Quaternion"]],
};
export function definition(type) {
  const [text, uses] = roots[type];
  return text + uses.map((d) => sep + "MSG: " + d + "\n" + deps[d]).join("") + "\n";
}
export const types = Object.keys(roots);
