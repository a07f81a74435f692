// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstddef>
#include <ios>
#include <ostream>
#include <utility>
#include <vector>

namespace hmcl::localize
{
/** A CSV file's columns, each a name and how a row writes its field: the header and every
 *  row come from the one list. A row's numbers are written with 6 digits (after the point,
 *  or significant ones: `floatField`) unless a column says otherwise. */
template <class Row>
class CsvTable
{
 public:
  struct TColumn
  {
    const char* name;
    void (*write)(std::ostream&, const Row&);
  };

  CsvTable(std::vector<TColumn> columns, std::ios_base::fmtflags floatField)
      : m_columns(std::move(columns)), m_floatField(floatField)
  {
  }

  std::size_t size() const { return m_columns.size(); }

  void header(std::ostream& o) const
  {
    for (std::size_t i = 0; i < m_columns.size(); ++i) o << (i ? "," : "") << m_columns[i].name;
    o << "\n";
  }

  void row(std::ostream& o, const Row& r) const
  {
    o.setf(m_floatField, std::ios_base::floatfield);
    o.precision(6);
    for (std::size_t i = 0; i < m_columns.size(); ++i)
    {
      if (i) o << ",";
      m_columns[i].write(o, r);
    }
    o << "\n";
  }

 private:
  std::vector<TColumn> m_columns;
  std::ios_base::fmtflags m_floatField;
};

}  // namespace hmcl::localize
