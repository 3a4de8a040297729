from glob import glob

from setuptools import find_packages, setup

package_name = "morvarid_drivers"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        ("share/" + package_name + "/profiles", glob("profiles/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Morvarid developers",
    maintainer_email="morvarid-dev@example.org",
    description="NMEA 0183 serial drivers for the Morvarid GNSS, compass, IMU and echo sounders.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "gnss_node = morvarid_drivers.gnss_node:main",
            "compass_node = morvarid_drivers.compass_node:main",
            "imu_node = morvarid_drivers.imu_node:main",
            "sonar_node = morvarid_drivers.sonar_node:main",
            "motor_board_node = morvarid_drivers.motor_board_node:main",
        ],
        # the node classes, for morvarid_container (morvarid_common.container)
        "morvarid_components": [
            "gnss_node = morvarid_drivers.gnss_node:GnssNode",
            "compass_node = morvarid_drivers.compass_node:CompassNode",
            "imu_node = morvarid_drivers.imu_node:ImuNode",
            "sonar_node = morvarid_drivers.sonar_node:SonarNode",
            "motor_board_node = morvarid_drivers.motor_board_node:MotorBoardNode",
        ],
    },
)
