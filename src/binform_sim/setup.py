from glob import glob

from setuptools import find_packages, setup

package_name = "binform_sim"
REPO = "../.."  # this package's folder is src/binform_sim of the repository

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        # The repository's scenarios, Foxglove layout and launch scripts, for a colcon
        # install (`ros2 run binform_sim binform run $(ros2 pkg prefix binform_sim)/share/...`)
        *(
            (f"share/{package_name}/{folder}", sorted(glob(f"{REPO}/{folder}/*.*")))
            for folder in (
                "config/paper",
                "config/sensing",
                "config/realtime",
                "config/foxglove",
                "launch",
            )
        ),
    ],
    install_requires=["setuptools"],
    # What the analysis needs and no node imports (package.xml: BINFORM_ANALYSIS=1)
    extras_require={
        "analysis": ["matplotlib", "pandas", "pyarrow"],
        "sweep": ["dask", "distributed", "matplotlib"],
    },
    zip_safe=True,
    maintainer="binform developers",
    maintainer_email="binform@example.org",
    description="binform: formation control with binary information (ROS 2 Jazzy)",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "plant_sim = binform_sim.plant.node:main",
            "binform = binform_sim.cli:main",
            "recorder = binform_sim.bag.recorder:main",
            "view_node = binform_sim.view.node:main",
        ],
    },
)
