from glob import glob

from setuptools import find_packages, setup

package_name = "morvarid_sim"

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
    description="Simulated Morvarid hull speaking the boat serial protocols through pseudo-terminals.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": ["sim_hull_node = morvarid_sim.sim_hull_node:main"],
        # the node classes, for morvarid_container (morvarid_common.container)
        "morvarid_components": ["sim_hull_node = morvarid_sim.sim_hull_node:SimHullNode"],
    },
)
