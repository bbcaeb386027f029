#include "tessera/scenegraph/node.h"

#include <algorithm>
#include <stdexcept>

namespace tessera::scenegraph {

const char* pass_name(Pass p) {
  return p == Pass::kOpaque ? "opaque" : "transparent";
}

Node& Node::add_child(std::unique_ptr<Node> child) {
  if (!child) throw std::runtime_error("node '" + name_ + "': add_child(nullptr)");
  children_.push_back(std::move(child));
  return *children_.back();
}

std::vector<std::size_t> back_to_front(const Node& parent, const Vec3& eye) {
  const auto& kids = parent.children();
  std::vector<double> distance(kids.size());
  std::vector<std::size_t> order(kids.size());
  for (std::size_t i = 0; i < kids.size(); ++i) {
    const Node& c = *kids[i];
    if (!c.bounds)
      throw std::runtime_error("back_to_front: child '" + c.name() + "' of '" + parent.name() +
                               "' has no bounds");
    distance[i] = length_squared(c.transform.transform_point(c.bounds->center()) - eye);
    order[i] = i;
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return distance[a] > distance[b]; });
  return order;
}

}  // namespace tessera::scenegraph
