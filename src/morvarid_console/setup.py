from pathlib import Path

from setuptools import find_packages, setup

package_name = "morvarid_console"
static = sorted(
    str(p.relative_to(package_name)) for p in Path(package_name, "static").rglob("*") if p.is_file()
)

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={package_name: static},
    include_package_data=True,
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="Morvarid developers",
    maintainer_email="morvarid-dev@example.org",
    description="Morvarid operator console: the office side of the shore link as a web page.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "morvarid_console = morvarid_console.cli:main",
        ],
    },
)
