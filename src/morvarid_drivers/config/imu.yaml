# imu_node defaults (morvarid_drivers.imu.ImuConfig documents them).
imu:
  ros__parameters:
    port: /dev/ttyUSB2
    baud: 115200
    frame_id: imu_link
    accept_missing_checksum: false
    max_line_length: 128   # $VNYMR lines are about 110 characters
    stale_timeout: 0.2
    lost_timeout: 2.0
    yaw_offset_deg: 0.0
    roll_pitch_sigma_deg: 0.5
    yaw_sigma_deg: 2.0
    gyro_sigma: 0.002
    accel_sigma: 0.05
