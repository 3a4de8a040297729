from glob import glob

from setuptools import find_packages, setup

package_name = "morvarid_foxglove"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Morvarid developers",
    maintainer_email="morvarid-dev@example.org",
    description="Morvarid's live graph for Foxglove / Lichtblick (Foxglove SDK, read-only, loopback).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "foxglove_node = morvarid_foxglove.foxglove_node:main",
        ],
        # the node class, for morvarid_container (morvarid_common.container)
        "morvarid_components": [
            "foxglove_node = morvarid_foxglove.foxglove_node:FoxgloveNode",
        ],
    },
)
