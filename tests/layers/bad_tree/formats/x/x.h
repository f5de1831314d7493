#pragma once
// Layering fixture: a format that includes core/ (refused).
#include "core/y/y.h"
#include "types/pose2.h"
