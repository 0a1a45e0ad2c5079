"""feeder_model: an ament_python ROS 2 package that also installs with pip into a plain venv."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "feeder_model"

setup(
    name=PACKAGE,
    version="0.1.0",
    description="Elastodynamic model of vibratory bowl feeders (Mucchi et al. 2013) "
                "with a ROS 2 node and an offline command line",
    long_description=open("README.md", encoding="utf-8").read(),
    long_description_content_type="text/markdown",
    license="Apache-2.0",
    python_requires=">=3.10",
    packages=find_packages(exclude=["tests", "tests.*", "bench", "bench.*"]),
    # the line status page (feeder-model view): every asset ships, no CDN
    package_data={"feeder_model.view": ["page/*.html", "page/*.js", "page/*.css", "page/*.svg",
                                        "page/vendor/*"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", sorted(glob("config/*.yaml"))),
        (f"share/{PACKAGE}/launch", sorted(glob("launch/*.py"))),
    ],
    install_requires=["numpy", "scipy", "PyYAML", "setuptools",
                      # the flexible bowl (feeder_model.bowl): a finite-element model of the bowl
                      "scikit-fem>=10"],
    extras_require={
        # The ROS 2 Jazzy wheels from PyPI. Not a hard requirement, so that a user with apt ROS
        # (whose rclpy comes from /opt/ros/jazzy) does not get a second rclpy.
        "ros": ["ros-jazzy-rclpy[fastrtps]", "ros-jazzy-common-interfaces"],
        "plot": ["matplotlib"],
        "test": ["pytest", "pytest-xdist", "hypothesis", "matplotlib", "import-linter", "pyflakes"],
        "bench": ["control"],
        # ROS 2 bags (MCAP) of time-domain runs, and the CLI's progress bar on long runs.
        "mcap": ["mcap", "mcap-ros2-support"],
        "progress": ["tqdm"],
        # Tolerance studies: global sensitivity (Sobol indices), a Dask cluster for scale, and
        # numba for the batched model (feeder_model.batch.kernel, one compiled loop).
        "studies": ["SALib", "dask[distributed]", "tqdm", "numba>=0.61"],
        # The documentation site (docs/, built by tests/test_docs.py with warnings as errors).
        "docs": ["sphinx>=8", "myst-parser>=4", "furo"],
        # Lab data for `feeder-model identify`: UFF files (pyuff 2.5.x runs on Python 3.11),
        # modal identification (sdypy-EMA 0.31: its Model API) and ROS 2 bags (mcap reader).
        "measurement": ["pyuff>=2.4,<2.6", "sdypy-EMA>=0.31,<0.32", "mcap", "mcap-ros2-support"],
        # `feeder-model assembly` and feeder_assembly_node: the assembly machine's discrete
        # events (cycles, breakdowns, jams) on SimPy.
        "assembly": ["simpy>=4"],
        # scripts/mutation.sh: mutation testing of the physics and control modules
        "mutation": ["mutmut>=3.8,<4"],
        # the line status page's browser tests (Playwright driving Debian's chromium, which
        # scripts/setup_browser.sh installs; Playwright's own browser downloads are not used)
        "browser": ["playwright"],
        # `feeder-model view` and feeder_view_node: the live server (Foxglove WebSocket
        # protocol, MCAP recording, layouts); websockets: the port's front that takes both
        # subprotocol names (view/subprotocol_front: its HTTP parser), the tests' client.
        "view": ["foxglove-sdk>=0.30,<0.31", "websockets>=17"],
    },
    zip_safe=True,
    maintainer="feeder_model developers",
    maintainer_email="maintainers@users.noreply.example",
    entry_points={
        "console_scripts": [
            "feeder-model = feeder_model.cli.main:main",
            "feeder_model_node = feeder_model.ros.executables:feeder_model_node",
            "feeder_model_demo = feeder_model.ros.demo_client:main",
            "feeder_model_managed_node = feeder_model.ros.executables:feeder_model_managed_node",
            "feeder_line = feeder_model.ros.executables:feeder_line",
            "feeder_sim_node = feeder_model.ros.executables:feeder_sim_node",
            "feeder_controller_node = feeder_model.ros.executables:feeder_controller_node",
            "feeder_accelerometer_node = feeder_model.ros.executables:feeder_accelerometer_node",
            "feeder_assembly_node = feeder_model.ros.executables:feeder_assembly_node",
            "feeder_view_node = feeder_model.ros.executables:feeder_view_node",
        ],
    },
)
