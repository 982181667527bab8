from setuptools import find_packages, setup

PACKAGE = "navgrasp_cli"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="navgrasp developers",
    maintainer_email="dev@navgrasp.invalid",
    description="ros2-compatible command (run, topic, node, bag) for navgrasp",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "ros2 = navgrasp_cli.main:main",
        ],
    },
)
