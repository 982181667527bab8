from glob import glob

from setuptools import find_packages, setup

PACKAGE = "planner"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="navgrasp developers",
    maintainer_email="dev@navgrasp.invalid",
    description="Global path planning on a costmap and path following for the skid-steer base",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "planner_node = planner.planner_node:main",
        ],
    },
)
