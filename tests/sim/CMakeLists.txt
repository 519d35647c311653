# owned by the sim work; see tests/CMakeLists.txt
