<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>binform_sim</name>
  <version>0.1.0</version>
  <description>Plant simulator of strictly passive agents with matched disturbances, and the binform run harness: scenarios and validation, centralized reference run, launcher, recorder, analysis and the binform command line.</description>
  <maintainer email="binform@example.org">binform developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>binform_common</exec_depend>
  <exec_depend>binform_agent</exec_depend>
  <exec_depend>binform_sensor</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-rosbags</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-argcomplete</exec_depend>
  <exec_depend>python3-lz4</exec_depend>
  <exec_depend>python3-mcap</exec_depend>
  <exec_depend>python3-websockets</exec_depend>
  <exec_depend>python3-protobuf</exec_depend>
  <!-- The analysis (binform analyze, compare, export, animate, sweep, and the figures at the
       end of binform run): no node imports these, so a deployment of the plant, recorder or
       view node goes without them; rosdep installs them with BINFORM_ANALYSIS=1
       (`BINFORM_ANALYSIS=1 rosdep install ...`), pip with the extras of setup.py
       (`pip install src/binform_sim[analysis,sweep]`) or requirements.txt. -->
  <exec_depend condition="$BINFORM_ANALYSIS == 1">python3-matplotlib</exec_depend>
  <exec_depend condition="$BINFORM_ANALYSIS == 1">python3-pandas</exec_depend>
  <exec_depend condition="$BINFORM_ANALYSIS == 1">python3-pyarrow</exec_depend>
  <exec_depend condition="$BINFORM_ANALYSIS == 1">python3-dask</exec_depend>
  <exec_depend condition="$BINFORM_ANALYSIS == 1">python3-distributed</exec_depend>
  <!-- From PyPI only (requirements.txt has the tested versions): foxglove-sdk (the live view),
       mcap-ros2-support, backports.zstd (MCAP chunk compression); optional: bokeh (the Dask
       dashboard of a sweep: without it a sweep runs and says no dashboard is served). -->
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
