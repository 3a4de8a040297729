from setuptools import find_packages, setup

package_name = "morvarid_campaign"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    # pinned in requirements.lock; the rest of the stack comes from the workspace
    install_requires=["setuptools", "pyarrow>=20", "ray>=2.40", "pyyaml", "numpy", "matplotlib"],
    zip_safe=True,
    maintainer="Morvarid developers",
    maintainer_email="morvarid-dev@example.org",
    description="Morvarid campaigns: Monte Carlo sweeps of the simulated closed loop and "
    "batches of bag jobs, on a local process pool or Ray (morvarid campaign).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [],
    },
)
