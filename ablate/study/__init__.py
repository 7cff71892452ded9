"""A whole study: the layer that trains, evaluates and decides (launch by looks), above run/, evaluate/ and report/."""
