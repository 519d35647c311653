# owned by the offline work; see tests/CMakeLists.txt
