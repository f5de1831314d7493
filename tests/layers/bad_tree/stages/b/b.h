#pragma once
// Layering fixture.
