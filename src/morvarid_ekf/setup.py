from glob import glob

from setuptools import find_packages, setup

package_name = "morvarid_ekf"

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
    description="Extended Kalman filter over the Morvarid Fossen hull model.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": ["ekf_node = morvarid_ekf.ekf_node:main"],
        # the node classes, for morvarid_container (morvarid_common.container)
        "morvarid_components": ["ekf_node = morvarid_ekf.ekf_node:EkfNode"],
    },
)
