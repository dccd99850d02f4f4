# The sweep tool's tests (python/tests, pytest in the .venv scripts/install-deps.sh
# makes), each file its own ctest test. They drive the real `stochz sweep`.
set(STOCHZ_VENV_PYTHON ${CMAKE_SOURCE_DIR}/.venv/bin/python)
foreach(t spec_errors docs_specs plot tables resume kill_worker)
  add_test(NAME Sweep.${t}
           COMMAND ${STOCHZ_VENV_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_${t}.py)
  set_tests_properties(Sweep.${t} PROPERTIES TIMEOUT 600
    ENVIRONMENT "STOCHZ_BINARY=$<TARGET_FILE:stochz>;PYTHONPATH=${CMAKE_CURRENT_SOURCE_DIR};SC_COPYRIGHT_MESSAGE=DISABLE")
endforeach()
# Each starts a Dask cluster (2 worker processes): not two at once on 2 cores.
set_tests_properties(Sweep.tables Sweep.resume Sweep.kill_worker PROPERTIES RESOURCE_LOCK dask_cluster)
