// Pulls `value` toward its previous one: a delay of about `lag` frames (the first value,
// before anything is `primed`, taken as it is).
#pragma once

namespace retarget::composite {

template <class T>
void Follow(T* previous, const T& value, double lag, bool primed) {
  if (!primed) {
    *previous = value;
    return;
  }
  const double k = 1.0 / (1.0 + lag);
  *previous = *previous + k * (value - *previous);
}

}  // namespace retarget::composite
