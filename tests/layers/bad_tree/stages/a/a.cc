// Layering fixture: a stage that includes another stage (refused) and its own folder.
#include "stages/a/a.h"
#include "stages/b/b.h"
#include "core/y/y.h"
