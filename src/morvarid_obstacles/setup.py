from setuptools import find_packages, setup

package_name = "morvarid_obstacles"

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
    description="Morvarid obstacle tracking: lidar scans and ultrasonic ranges into tracked "
    "obstacles in map (obstacle_node).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": ["obstacle_node = morvarid_obstacles.obstacle_node:main"],
        "morvarid_components": ["obstacle_node = morvarid_obstacles.obstacle_node:ObstacleNode"],
    },
)
