# owned by the firmware work; see tests/CMakeLists.txt
