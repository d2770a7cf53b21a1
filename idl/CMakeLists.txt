# The IDL types (module kneecosim) are generated here by fastddsgen at build time.
