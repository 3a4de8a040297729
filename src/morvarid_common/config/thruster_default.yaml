# Thrust vs PWM pulse width of ONE thruster: the calibration motor_board_node uses to
# turn the mixer's newtons into pulse widths (and the simulated board to turn them back).
#
# THIS IS A DEFAULT, NOT A MEASUREMENT OF MORVARID'S THRUSTERS. Its shape is that of a
# common hobby-grade 12-16 V thruster with a bidirectional ESC: Blue Robotics' public
# T200 curve at 16 V (read approximately off the published chart: dead band about
# 1475-1525 us, about 5.25 kgf ahead at 1900 us and 4.07 kgf astern at 1100 us), scaled
# by 150 N / 5.25 kgf so that full ahead is the 150 N per side the mixer and the
# simulator assume (morvarid_guidance/config/mixer.yaml max_thrust). Replace it with a
# bollard-pull measurement of each of the boat's thrusters (same layout, one file per
# thruster; set measured: true and say where and when).
name: default (T200 16 V curve shape, scaled to 150 N)
measured: false
neutral_us: 1500
points:  # [pulse width us, thrust N], pulse widths increasing, thrust non-decreasing
  - [1100, -116.3]
  - [1150, -102.9]
  - [1200, -82.9]
  - [1250, -62.9]
  - [1300, -44.3]
  - [1350, -27.1]
  - [1400, -13.4]
  - [1450, -2.9]
  - [1475, 0.0]
  - [1525, 0.0]
  - [1550, 3.4]
  - [1600, 17.1]
  - [1650, 34.3]
  - [1700, 54.3]
  - [1750, 77.1]
  - [1800, 101.4]
  - [1850, 125.7]
  - [1900, 150.0]
