from glob import glob

from setuptools import find_packages, setup

PACKAGE = "fsm"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={"fsm": ["kb/*.pl"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="navgrasp developers",
    maintainer_email="dev@navgrasp.invalid",
    description="The mission state machine and its Prolog knowledge base",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "fsm_node = fsm.fsm_node:main",
        ],
    },
)
