from setuptools import find_packages, setup

package_name = "morvarid_report"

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
    description="Morvarid reports of bags: per-line cross-track statistics, plots and the "
    "bathymetric products (morvarid report, morvarid bathy).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [],
    },
)
