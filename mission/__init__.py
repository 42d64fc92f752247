"""Mission files for ground stations and vehicles: the geodetic frame, the waypoints of a
plan, MAVLink WPL and QGroundControl .plan files and their upload, KML and GeoJSON."""
