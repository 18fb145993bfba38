"""ament_python package aclm_planner; also pip-installable (``pip install -e aclm_planner``)."""
from glob import glob

from setuptools import find_namespace_packages, setup

PACKAGE = "aclm_planner"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_namespace_packages(include=[PACKAGE, PACKAGE + ".*"]),
    include_package_data=True,
    package_data={PACKAGE: ["data/**/*", "gcs/static/**/*"]},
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
        "Contingency landing planner of ACLM: glide model, landing-site selection, gradient-guided "
        "search, Dubins baseline, validator, nodes and MAVLink bridge."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'planner_node = aclm_planner.nodes.planner_node:main',
            'site_selection_node = aclm_planner.nodes.site_selection_node:main',
            'mavlink_bridge_node = aclm_planner.nodes.mavlink_bridge_node:main',
            'c182_sim_node = aclm_planner.nodes.sim_node:main',
            'gcs_web_node = aclm_planner.nodes.gcs_web_node:main',
            'wind_estimator_node = aclm_planner.nodes.wind_estimator_node:main',
            'aclm-sites = aclm_planner.cli.sites:main',
            'aclm-plan = aclm_planner.cli.plan:main',
            'aclm-bench = aclm_planner.bench.cli:main',
            'aclm-fly = aclm_planner.cli.fly:main',
            'aclm-coverage = aclm_planner.cli.coverage:main',
        ],
    },
)
