#pragma once
// Layering fixture: core over formats (allowed).
#include "formats/x/x.h"
