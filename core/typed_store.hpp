#pragma once
// One value per type, default-constructed on first use: the configuration sections of tasks that a
// config struct does not name (a task added through exp/task_registry.cpp keeps its section here,
// so TrainConfig need not change for it). Copyable, like the structs that hold it.
#include <any>
#include <map>
#include <typeindex>

namespace sapps {

class TypedStore {
 public:
  template <class T>
  T& get() {
    std::any& slot = values_[std::type_index(typeid(T))];
    if (!slot.has_value()) slot = T{};
    return std::any_cast<T&>(slot);
  }
  // The stored value, or T's defaults when none was stored.
  template <class T>
  const T& get() const {
    static const T defaults{};
    const auto it = values_.find(std::type_index(typeid(T)));
    return it == values_.end() ? defaults : std::any_cast<const T&>(it->second);
  }

 private:
  std::map<std::type_index, std::any> values_;
};

}  // namespace sapps
