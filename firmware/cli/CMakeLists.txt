# firmware/cli: the touchshell command-line tool (git-style subcommands).
add_executable(touchshell touchshell.cpp board_command.cpp board_devices.cpp case_command.cpp cameras_command.cpp calibrate_command.cpp calibrate_live.cpp calibrate_scan.cpp eval_calibration_command.cpp lut_command.cpp mesh_command.cpp calibrated_patient.cpp patient_command.cpp patient_exam_command.cpp render_command.cpp landmarks_command.cpp shell_truth.cpp sense_command.cpp record_command.cpp sim_command.cpp store_command.cpp)
target_link_libraries(touchshell PRIVATE touchshell_core touchshell_sim touchshell_calib touchshell_eval touchshell_sense touchshell_render touchshell_patient touchshell_store touchshell_hw touchshell_app opencv_imgcodecs opencv_imgproc
                      CLI11::CLI11 touchshell_warnings)
