from glob import glob

from setuptools import find_packages, setup

package_name = "morvarid_guidance"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        ("share/" + package_name + "/config/missions", glob("config/missions/*.yaml")),
        ("share/" + package_name + "/profiles", glob("profiles/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Morvarid developers",
    maintainer_email="morvarid-dev@example.org",
    description="Survey planner, search-ball and LOS guidance laws and the differential-thrust mixer.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "planner_node = morvarid_guidance.planner_node:main",
            "guidance_node = morvarid_guidance.guidance_node:main",
            "mixer_node = morvarid_guidance.mixer_node:main",
        ],
        # the node classes, for morvarid_container (morvarid_common.container)
        "morvarid_components": [
            "planner_node = morvarid_guidance.planner_node:PlannerNode",
            "guidance_node = morvarid_guidance.guidance_node:GuidanceNode",
            "mixer_node = morvarid_guidance.mixer_node:MixerNode",
        ],
    },
)
