"""ament_python package definition for ehaco_ros.

The ROS 2 client libraries are deliberately *not* in install_requires: on a real
ROS 2 Jazzy install they come from the system (apt/rosdep), and from
requirements-ros.txt (PyPI wheels) everywhere else.
"""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "ehaco_ros"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml") + glob("config/*.rviz")),
        (f"share/{PACKAGE}/config/maps", glob("config/maps/*")),
    ],
    install_requires=["numpy", "numba", "PyYAML", "Pillow", "setuptools"],
    extras_require={"plot": ["matplotlib"]},
    zip_safe=False,
    maintainer="ehaco_ros developers",
    maintainer_email="ehaco_ros@example.com",
    description="EH-ACO (enhanced heuristic ant colony optimisation) global planner for ROS 2",
    license="Apache-2.0",
    python_requires=">=3.10",
    entry_points={
        "console_scripts": [
            "planner = ehaco_ros.ros.node:main",
            "ehaco = ehaco_ros.cli:main",
        ],
    },
)
