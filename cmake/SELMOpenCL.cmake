# What the OpenCL kernel plugin needs, found or fetched at configure time; sets SELM_OPENCL_READY (and the reason
# when it is not ready in SELM_OPENCL_MISSING).
#  - OpenCL headers and the ICD loader (ocl-icd-opencl-dev), VkFFT (libvkfft-dev, header-only);
#  - libOpenMMOpenCL.so from OpenMM's plugins folder (libopenmm-plugins);
#  - the Lepton headers of the installed OpenMM: OpenCLContext.h includes them and libopenmm-dev does not ship them.
#    They come from Debian's source package of the installed version (apt-get source, which needs deb-src in the
#    apt sources), extracted into the build folder once; -DSELM_LEPTON_INCLUDE_DIR=... names another copy.
set(SELM_OPENCL_READY FALSE)
set(SELM_OPENCL_MISSING "")

find_package(OpenCL QUIET)
if(NOT OpenCL_FOUND)
    list(APPEND SELM_OPENCL_MISSING "the OpenCL headers and ICD loader (apt-get install ocl-icd-opencl-dev)")
endif()
find_path(VKFFT_INCLUDE_DIR vkFFT.h)
if(NOT VKFFT_INCLUDE_DIR)
    list(APPEND SELM_OPENCL_MISSING "VkFFT (apt-get install libvkfft-dev)")
endif()
if(NOT EXISTS "${OPENMM_INCLUDE_DIR}/openmm/opencl/OpenCLContext.h")
    list(APPEND SELM_OPENCL_MISSING "OpenMM's OpenCL headers (libopenmm-dev)")
endif()

# OpenMM's plugins folder: where Python's openmm says, else next to libOpenMM.
set(_selm_plugin_hints "${OPENMM_LIBRARY_DIR}/openmm/plugins" "${OPENMM_LIBRARY_DIR}/plugins")
if(Python3_EXECUTABLE)
    execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import openmm; print(openmm.Platform.getDefaultPluginsDirectory())"
                    OUTPUT_VARIABLE _selm_plugins OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE _selm_rc)
    if(_selm_rc EQUAL 0 AND _selm_plugins)
        list(PREPEND _selm_plugin_hints "${_selm_plugins}")
    endif()
endif()
find_library(OPENMM_OPENCL_LIBRARY OpenMMOpenCL HINTS ${_selm_plugin_hints} NO_DEFAULT_PATH)
if(NOT OPENMM_OPENCL_LIBRARY)
    list(APPEND SELM_OPENCL_MISSING "libOpenMMOpenCL.so in OpenMM's plugins folder (apt-get install libopenmm-plugins)")
endif()

# The Lepton headers of exactly the installed OpenMM.
set(SELM_LEPTON_INCLUDE_DIR "" CACHE PATH "A folder holding lepton/CustomFunction.h of the installed OpenMM version (default: fetched from Debian's source package)")
if(NOT SELM_LEPTON_INCLUDE_DIR AND EXISTS "${OPENMM_INCLUDE_DIR}/openmm/opencl/OpenCLContext.h")
    set(_selm_lepton "${CMAKE_BINARY_DIR}/lepton/include")
    if(NOT EXISTS "${_selm_lepton}/lepton/CustomFunction.h")
        execute_process(COMMAND dpkg-query -W -f=\${source:Version} libopenmm-dev OUTPUT_VARIABLE _selm_openmm_version ERROR_QUIET)
        set(_selm_source "${CMAKE_BINARY_DIR}/openmm-source")
        file(MAKE_DIRECTORY "${_selm_source}")
        message(STATUS "Fetching the Lepton headers of OpenMM ${_selm_openmm_version} from Debian's source package (apt-get source openmm)")
        execute_process(COMMAND apt-get source --download-only "openmm=${_selm_openmm_version}" WORKING_DIRECTORY "${_selm_source}"
                        RESULT_VARIABLE _selm_rc OUTPUT_QUIET ERROR_VARIABLE _selm_err)
        file(GLOB _selm_tarballs "${_selm_source}/openmm_*.orig.tar.*")
        if(_selm_tarballs)
            list(GET _selm_tarballs 0 _selm_tarball)
            execute_process(COMMAND tar -xf "${_selm_tarball}" --wildcards "*/libraries/lepton/include/*" WORKING_DIRECTORY "${_selm_source}" RESULT_VARIABLE _selm_rc)
            file(GLOB _selm_extracted LIST_DIRECTORIES true "${_selm_source}/*/libraries/lepton/include")
            if(_selm_extracted)
                list(GET _selm_extracted 0 _selm_dir)
                file(COPY "${_selm_dir}/" DESTINATION "${_selm_lepton}")
            endif()
        else()
            string(STRIP "${_selm_err}" _selm_err)
            message(STATUS "apt-get source openmm failed: ${_selm_err}")
        endif()
    endif()
    if(EXISTS "${_selm_lepton}/lepton/CustomFunction.h")
        set(SELM_LEPTON_HEADERS "${_selm_lepton}")
    endif()
elseif(SELM_LEPTON_INCLUDE_DIR)
    set(SELM_LEPTON_HEADERS "${SELM_LEPTON_INCLUDE_DIR}")
endif()
if(NOT SELM_LEPTON_HEADERS OR NOT EXISTS "${SELM_LEPTON_HEADERS}/lepton/CustomFunction.h")
    list(APPEND SELM_OPENCL_MISSING "the Lepton headers of the installed OpenMM (enable deb-src in /etc/apt/sources.list.d/debian.sources and apt-get update, as the README's set-up does, or pass -DSELM_LEPTON_INCLUDE_DIR)")
endif()

if(NOT SELM_OPENCL_MISSING)
    set(SELM_OPENCL_READY TRUE)
    get_filename_component(OPENMM_PLUGINS_DIR "${OPENMM_OPENCL_LIBRARY}" DIRECTORY)
endif()
