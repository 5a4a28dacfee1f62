cmake_minimum_required(VERSION 3.0.2)
project(gazebo_msgs)
find_package(catkin REQUIRED COMPONENTS message_generation geometry_msgs std_msgs)
add_message_files(DIRECTORY msg FILES ModelState.msg ModelStates.msg)
add_service_files(DIRECTORY srv FILES SpawnModel.srv DeleteModel.srv SetModelState.srv GetModelState.srv
  GetWorldProperties.srv GetModelProperties.srv)
generate_messages(DEPENDENCIES geometry_msgs std_msgs)
catkin_package(CATKIN_DEPENDS message_runtime geometry_msgs std_msgs)
