// Deliberate violation: a source of sim/ outside every room.
#pragma once
