# scripts/: every curated mutant still applies to the sources it names (no build, no tests; the
# mutation run itself is slow and stays out of the suite), so a change that moves a mutant's
# text is caught in CI rather than at the next mutation run.
add_test(NAME scripts.mutants_apply COMMAND bash scripts/mutants.sh --check
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(scripts.mutants_apply PROPERTIES TIMEOUT 120)
