"""The map-file readers by format; `ehaco_ros.maps` imports them all and turns a file into
the package's map model (`load_map`)."""
