from glob import glob

from setuptools import find_packages, setup

package_name = "morvarid_bathy"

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
    description="Morvarid survey product: georeferenced soundings, uncertainty (IHO S-44), "
    "quality flags, depth grids and their files (pure numpy core).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": ["bathy_node = morvarid_bathy.bathy_node:main"],
        # the node class, for morvarid_container (morvarid_common.container)
        "morvarid_components": ["bathy_node = morvarid_bathy.bathy_node:BathyNode"],
    },
)
