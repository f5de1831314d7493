# Broken inputs for every reader, run through the tools (README.md).
strata_test(corpus_test SOURCES corpus_test.cc LABELS format TIMEOUT 300)
