from glob import glob

from setuptools import find_packages, setup

PACKAGE = "perception"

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
    description="RGB-D perception: the red target, cubes and the table plane in the map",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "perception_node = perception.perception_node:main",
        ],
    },
)
