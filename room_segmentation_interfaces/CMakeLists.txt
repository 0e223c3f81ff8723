cmake_minimum_required(VERSION 3.8)
project(room_segmentation_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  msg/OutlineRing.msg
  msg/Room.msg
  msg/RoomArray.msg
  msg/RoomConnection.msg
  srv/GetRoomId.srv
  DEPENDENCIES geometry_msgs std_msgs
)

# Workaround for ROS 2 installed from Python wheels (see docs/ros.md): their exported
# *__rosidl_generator_py targets carry the include paths of the machine that built the wheels
# (/opt/python/...). Point those that do not exist at this interpreter's headers. On a normal
# ROS 2 install every path exists and nothing changes. Target properties are read at generate
# time, so fixing them after rosidl_generate_interfaces() (which imports more targets) works.
option(ROOM_SEGMENTATION_FIX_WHEEL_INCLUDES
  "Replace non-existent include paths of imported rosidl_generator_py targets" ON)
if(ROOM_SEGMENTATION_FIX_WHEEL_INCLUDES)
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
  get_directory_property(_imported IMPORTED_TARGETS)
  foreach(_target IN LISTS _imported)
    if(NOT _target MATCHES "__rosidl_generator_py$")
      continue()
    endif()
    get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
    if(NOT _dirs)
      continue()
    endif()
    set(_missing FALSE)
    foreach(_dir IN LISTS _dirs)
      if(NOT EXISTS "${_dir}")
        set(_missing TRUE)
      endif()
    endforeach()
    if(_missing)
      message(STATUS "Fixing include directories of ${_target}")
      set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES
        "${Python3_INCLUDE_DIRS};${Python3_NumPy_INCLUDE_DIRS}")
    endif()
  endforeach()
endif()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
