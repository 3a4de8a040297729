from setuptools import find_packages, setup

package_name = "morvarid_bag"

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
    description="Morvarid bags: rosbag2 MCAP writer, reader, repair and replay time line "
    "(rclpy-free), the recorder and player nodes.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "recorder_node = morvarid_bag.recorder_node:main",
            "player_node = morvarid_bag.player_node:main",
        ],
        # the node classes, for morvarid_container (morvarid_common.container)
        "morvarid_components": [
            "recorder_node = morvarid_bag.recorder_node:RecorderNode",
            "player_node = morvarid_bag.player_node:PlayerNode",
        ],
    },
)
