/* Empty: Debian ships no generated style list; the plugin needs none of its entries. */
