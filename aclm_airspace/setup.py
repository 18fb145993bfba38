"""ament_python package aclm_airspace; also pip-installable (``pip install -e aclm_airspace``)."""
from glob import glob

from setuptools import find_namespace_packages, setup

PACKAGE = "aclm_airspace"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_namespace_packages(include=[PACKAGE, PACKAGE + ".*"]),
    include_package_data=True,
    package_data={PACKAGE: ["data/**/*", "schemas/*.json"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="ACLM developers",
    maintainer_email="aclm-dev@example.org",
    description=(
        "Airspace risk model of ACLM: ADS-B traffic density, polyhedral corridors and no-fly zones, "
        "population, compiled scenarios; airspace_node."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'airspace_node = aclm_airspace.nodes.airspace_node:main',
            'aclm-airspace = aclm_airspace.cli:main',
            'traffic_node = aclm_airspace.nodes.traffic_node:main',
            'aclm-adsb-replay = aclm_airspace.live.replay:main',
        ],
    },
)
