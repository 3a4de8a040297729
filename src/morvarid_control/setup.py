from glob import glob

from setuptools import find_packages, setup

package_name = "morvarid_control"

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
    description="Morvarid control modes (manual, RC, GUI, autonomous), failsafes and the TCP shore link.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "mode_arbiter_node = morvarid_control.mode_arbiter_node:main",
            "shore_link_node = morvarid_control.shore_link_node:main",
        ],
        # the node classes, for morvarid_container (morvarid_common.container)
        "morvarid_components": [
            "mode_arbiter_node = morvarid_control.mode_arbiter_node:ModeArbiterNode",
            "shore_link_node = morvarid_control.shore_link_node:ShoreLinkNode",
        ],
    },
)
