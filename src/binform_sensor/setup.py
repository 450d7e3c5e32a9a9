from glob import glob

from setuptools import find_packages, setup

package_name = "binform_sensor"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="binform developers",
    maintainer_email="binform@example.org",
    description="binform: formation control with binary information (ROS 2 Jazzy)",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "sensor_node = binform_sensor.node:main",
        ],
    },
)
