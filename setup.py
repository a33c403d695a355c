"""hrc_bridge: a pure-Python, ROS 1-compatible port of the supportive human-robot collaboration system."""

from setuptools import find_packages, setup

# launch_scripts/ and bags/ stay at the top of the checkout (where users look for them) and install as
# the package data hrc_bridge/launch_scripts and hrc_bridge/bags: ``$(find hrc_bridge)`` is the
# checkout in an editable install and the installed package otherwise (see hrc_bridge.resources).
setup(
    name="hrc_bridge",
    version="0.1.0",
    description=(
        "Pure-Python ROS 1-compatible port of 'How to be Helpful? Supportive Behaviors for HRC': "
        "rospy over Zenoh, rosbag tooling, POMCP supportive planner, pybullet Baxter, vision."
    ),
    # pybullet, the robot's simulator, has wheels for CPython 3.10 and 3.11 only: on 3.12+ pip would
    # compile it from source, which is untested here.
    python_requires=">=3.10,<3.12",
    license="BSD-3-Clause",
    license_files=["LICENSE"],
    classifiers=[
        "License :: OSI Approved :: BSD License",
        "Programming Language :: Python :: 3.10",
        "Programming Language :: Python :: 3.11",
        "Operating System :: POSIX :: Linux",
    ],
    packages=[
        *find_packages(include=["hrc_bridge", "hrc_bridge.*"]),
        "hrc_bridge.launch_scripts",
        "hrc_bridge.bags",
    ],
    package_dir={"hrc_bridge.launch_scripts": "launch_scripts", "hrc_bridge.bags": "bags"},
    include_package_data=True,
    package_data={
        "hrc_bridge": [
            "msg/definitions/*/*.xml",
            "msg/definitions/*/msg/*.msg",
            "msg/definitions/*/srv/*.srv",
            "planner/tasks/*.json",
            "launch/packages/*/package.xml",
            "launch/packages/*/launch/*.launch",
        ],
        "hrc_bridge.launch_scripts": ["*.launch"],
        "hrc_bridge.bags": ["*.bag", "*.md"],
    },
    install_requires=[
        "rosbags>=0.11,<0.12",
        "numpy>=1.24",
        "opencv-python-headless>=4.8",
        "pybullet>=3.2.5",
        "eclipse-zenoh>=1.4,<2",
        "example-robot-data>=4",
        "lz4>=4",
        "PyYAML>=6",
        "tqdm>=4.60",
        "matplotlib>=3.7",
        "websockets>=13",
        "cbor2>=5.4",
        "Pillow>=9",
        "mcap>=1.1",
        "mcap-ros1-support>=0.7",
    ],
    extras_require={
        "test": [
            "pytest>=8",
            "pytest-timeout>=2",
            "pytest-xdist>=3",
            "ruff>=0.17,<0.18",
            "mypy>=2.4,<2.5",
            "roslibpy>=1.5",
            "distributed>=2024.1",
        ],
        "cluster": ["distributed>=2024.1"],
    },
    entry_points={
        "console_scripts": ["hrc-bridge = hrc_bridge.cli:main"],
    },
)
