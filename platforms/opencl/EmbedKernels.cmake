# cmake -P: writes OUTPUT, a C++ file defining SELM::openclSELMSource as the concatenation of SOURCES (|-separated).
string(REPLACE "|" ";" files "${SOURCES}")
set(text "")
foreach(file ${files})
    file(READ "${file}" content)
    string(APPEND text "${content}\n")
endforeach()
file(WRITE "${OUTPUT}" "// Generated from platforms/opencl/kernels/*.cl by EmbedKernels.cmake; do not edit.\nnamespace SELM {\nextern const char* openclSELMSource;\nconst char* openclSELMSource = R\"SELMCL(${text})SELMCL\";\n}\n")
