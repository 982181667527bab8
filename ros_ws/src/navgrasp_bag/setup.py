from glob import glob

from setuptools import find_packages, setup

PACKAGE = "navgrasp_bag"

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
    description="MCAP recorder and player in rosbag2's format",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "recorder_node = navgrasp_bag.recorder_node:main",
            "ros2_bag_record = navgrasp_bag.record_cli:record",
            "ros2_bag_recover = navgrasp_bag.record_cli:recover_main",
            "ros2_bag_play = navgrasp_bag.player:main",
            "ros2_bag_info = navgrasp_bag.info:main",
        ],
    },
)
