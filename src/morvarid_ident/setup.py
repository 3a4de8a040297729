from setuptools import find_packages, setup

package_name = "morvarid_ident"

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
    description="Morvarid system identification of the hull from bags (morvarid identify, "
    "morvarid resim).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [],
    },
)
