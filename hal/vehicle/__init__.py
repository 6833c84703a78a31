"""The UDP vehicle link (thesis 5.1, 5.2.2): breadcrumbs to the Vehicle Controller, physical
state back, and the Global Mapper's query/response protocol."""
