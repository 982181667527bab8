from glob import glob

from setuptools import find_packages, setup

PACKAGE = "navgrasp_common"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.xml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="navgrasp developers",
    maintainer_email="dev@navgrasp.invalid",
    description="Shared node infrastructure and contract values of navgrasp",
    license="Apache-2.0",
    entry_points={"console_scripts": []},
)
