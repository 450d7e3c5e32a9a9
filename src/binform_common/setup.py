from setuptools import find_packages, setup

package_name = "binform_common"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="binform developers",
    maintainer_email="binform@example.org",
    description="binform: the lockstep protocol shared by all binform nodes",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "component_container = binform_common.ros.container:main",
        ],
    },
)
