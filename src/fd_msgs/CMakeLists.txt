cmake_minimum_required(VERSION 3.16)
project(fd_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)

# The PyPI ROS 2 wheels export imported targets whose include directories point at the
# machine they were built on (/opt/python/cp3xx-.../include/...). Correct them here, in this
# package only: drop include paths that do not exist and add this interpreter's Python and
# NumPy include directories. Nothing outside the workspace is modified. On a system ROS 2
# install every path exists and this block changes nothing.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)
function(fd_fix_imported_includes)
  foreach(tgt ${ARGN})
    if(TARGET ${tgt})
      get_target_property(_incs ${tgt} INTERFACE_INCLUDE_DIRECTORIES)
      if(_incs)
        set(_keep "")
        set(_dropped FALSE)
        foreach(_d ${_incs})
          if(_d MATCHES "^\\$<" OR EXISTS "${_d}")
            list(APPEND _keep "${_d}")
          else()
            set(_dropped TRUE)
          endif()
        endforeach()
        if(_dropped)
          list(APPEND _keep ${Python3_INCLUDE_DIRS} ${Python3_NumPy_INCLUDE_DIRS})
          list(REMOVE_DUPLICATES _keep)
          set_target_properties(${tgt} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_keep}")
        endif()
      endif()
    endif()
  endforeach()
endfunction()
foreach(_pkg std_msgs builtin_interfaces)
  foreach(_suffix
      __rosidl_generator_c __rosidl_generator_cpp __rosidl_generator_py
      __rosidl_typesupport_c __rosidl_typesupport_cpp
      __rosidl_typesupport_introspection_c __rosidl_typesupport_introspection_cpp
      __rosidl_typesupport_fastrtps_c __rosidl_typesupport_fastrtps_cpp)
    fd_fix_imported_includes(${_pkg}::${_pkg}${_suffix})
  endforeach()
endforeach()

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/RoadProfile.msg"
  "msg/WorkingSpace.msg"
  "msg/DamperMotion.msg"
  "msg/ValveCommand.msg"
  "msg/FrictionForce.msg"
  "msg/DriveState.msg"
  "msg/VehicleState.msg"
  "msg/ControllerStatus.msg"
  DEPENDENCIES std_msgs builtin_interfaces
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
