"""ament_python package aclm_msgs_json; also pip-installable (``pip install -e aclm_msgs_json``)."""
from glob import glob

from setuptools import find_namespace_packages, setup

PACKAGE = "aclm_msgs_json"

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
        "JSON message contract of the ACLM suite: schemas, encode/decode with validation, error "
        "codes."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'ros_env = aclm_msgs_json.ros_env:main',
            'json_echo_node = aclm_msgs_json.nodes.echo_node:main',
        ],
    },
)
