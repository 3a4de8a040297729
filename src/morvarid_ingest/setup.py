from setuptools import find_packages, setup

package_name = "morvarid_ingest"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Morvarid developers",
    maintainer_email="morvarid-dev@example.org",
    description="Field recordings in: raw NMEA 0183 logs and other boats' ROS 2 bags "
    "turned into bags the Morvarid graph replays, reports and maps (no rclpy).",
    license="Apache-2.0",
    entry_points={"console_scripts": []},
)
