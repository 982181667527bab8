from glob import glob

from setuptools import find_packages, setup

PACKAGE = "navgrasp_eval"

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
    description="Evaluation-only nodes and tools of navgrasp (may read ground truth)",
    license="Apache-2.0",
    entry_points={"console_scripts": ["observer = navgrasp_eval.observer:main",
                                      "referee = navgrasp_eval.referee:main"]},
)
