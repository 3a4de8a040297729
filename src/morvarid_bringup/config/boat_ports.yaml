# The boat's serial ports (edit for the IPC's wiring; by-id paths survive re-plugging).
# Any pyserial URL works too (socket://HOST:PORT for a sounder on the LAN).
gnss:
  ros__parameters:
    port: /dev/serial/by-id/morvarid-gnss
    baud: 38400
compass:
  ros__parameters:
    port: /dev/serial/by-id/morvarid-compass
    baud: 4800
imu:
  ros__parameters:
    port: /dev/serial/by-id/morvarid-imu
    baud: 115200
sonar:
  ros__parameters:
    names: [port, center, stbd]
    ports: [/dev/serial/by-id/morvarid-sonar-port, /dev/serial/by-id/morvarid-sonar-center,
            /dev/serial/by-id/morvarid-sonar-stbd]
motor_board:
  ros__parameters:
    port: /dev/serial/by-id/morvarid-board
    baud: 115200
