#pragma once
// The iceoryx C binding, for C++: its headers carry no extern "C" of their own.
extern "C" {
#include <iceoryx_binding_c/log.h>
#include <iceoryx_binding_c/publisher.h>
#include <iceoryx_binding_c/runtime.h>
#include <iceoryx_binding_c/subscriber.h>
#include <iceoryx_binding_c/user_trigger.h>
#include <iceoryx_binding_c/wait_set.h>
}
