#pragma once
//! CGAL 2D mesh criteria whose size bound varies over the plane: a face is
//! too big when its longest edge exceeds the bound at its centroid, then bad
//! when its smallest angle is below the angle bound. The proxies' skirts and
//! their padding are meshed with it. CGAL's mesher headers: include this in
//! the .cpp files that mesh, nowhere else.

#include <CGAL/Delaunay_mesh_size_criteria_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>

namespace scales {

//! `SizeAt` is callable as double(double x, double y): the edge bound there.
template <class Cdt, class SizeAt>
class GradedSizeCriteria : public CGAL::Delaunay_mesh_size_criteria_2<Cdt> {
public:
  using Base = CGAL::Delaunay_mesh_size_criteria_2<Cdt>;
  using Quality = typename Base::Quality;

  // The angle bound lives in a virtual base: the most derived class sets it.
  GradedSizeCriteria(double aspect_bound, const SizeAt& size)
      : CGAL::Delaunay_mesh_criteria_2<Cdt>(aspect_bound), Base(aspect_bound, 1.0), size_(&size) {}

  class Is_bad : public Base::Is_bad {
  public:
    Is_bad(const GradedSizeCriteria& c) : Base::Is_bad(c.bound(), 1.0, c.traits), size_(c.size_) {}
    using Base::Is_bad::operator();
    CGAL::Mesh_2::Face_badness operator()(const typename Cdt::Face_handle& fh, Quality& q) const {
      const auto& pa = fh->vertex(0)->point();
      const auto& pb = fh->vertex(1)->point();
      const auto& pc = fh->vertex(2)->point();
      double e[3] = {CGAL::squared_distance(pb, pc), CGAL::squared_distance(pc, pa), CGAL::squared_distance(pa, pb)};
      std::sort(e, e + 3);
      const double h = (*size_)((pa.x() + pb.x() + pc.x()) / 3, (pa.y() + pb.y() + pc.y()) / 3);
      q.second = e[2] / (h * h);
      if (q.size() > 1) {
        q.first = 1;  // too big: split first, the angle does not matter
        return CGAL::Mesh_2::IMPERATIVELY_BAD;
      }
      const double area = 2 * CGAL::area(pa, pb, pc);
      q.first = area * area / (e[2] * e[1]);  // squared sine of the smallest angle
      return q.sine() < this->B ? CGAL::Mesh_2::BAD : CGAL::Mesh_2::NOT_BAD;
    }

  private:
    const SizeAt* size_;
  };

  Is_bad is_bad_object() const { return Is_bad(*this); }

private:
  const SizeAt* size_;
};

}  // namespace scales
